// Python bindings of the sets layer.
#include "bindings.hpp"

namespace trackmpc::python {
void bind_sets(py::module_& /*m*/) {}
}  // namespace trackmpc::python
