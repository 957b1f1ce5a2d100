// Python bindings of the model layer.
#include "bindings.hpp"

namespace trackmpc::python {
void bind_model(py::module_& /*m*/) {}
}  // namespace trackmpc::python
