// Python bindings of the io layer.
#include "bindings.hpp"

namespace trackmpc::python {
void bind_io(py::module_& /*m*/) {}
}  // namespace trackmpc::python
