// Python bindings of the multicopter layer.
#include "bindings.hpp"

namespace trackmpc::python {
void bind_multicopter(py::module_& /*m*/) {}
}  // namespace trackmpc::python
