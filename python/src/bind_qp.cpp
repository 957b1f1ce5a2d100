// Python bindings of the qp layer.
#include "bindings.hpp"

namespace trackmpc::python {
void bind_qp(py::module_& /*m*/) {}
}  // namespace trackmpc::python
