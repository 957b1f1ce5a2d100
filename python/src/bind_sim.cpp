// Python bindings of the sim layer.
#include "bindings.hpp"

namespace trackmpc::python {
void bind_sim(py::module_& /*m*/) {}
}  // namespace trackmpc::python
