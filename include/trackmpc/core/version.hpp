#pragma once

namespace trackmpc {
/// The library version, "major.minor.patch".
const char* version() noexcept;
}  // namespace trackmpc
