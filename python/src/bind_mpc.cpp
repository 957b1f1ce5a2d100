// Python bindings of the mpc layer.
#include "bindings.hpp"

namespace trackmpc::python {
void bind_mpc(py::module_& /*m*/) {}
}  // namespace trackmpc::python
