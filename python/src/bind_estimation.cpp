// Python bindings of the estimation layer.
#include "bindings.hpp"

namespace trackmpc::python {
void bind_estimation(py::module_& /*m*/) {}
}  // namespace trackmpc::python
