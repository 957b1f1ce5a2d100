#pragma once
// core/: errors, status codes, Eigen aliases, argument checks.
#include "trackmpc/core/check.hpp"
#include "trackmpc/core/error.hpp"
#include "trackmpc/core/progress.hpp"
#include "trackmpc/core/status.hpp"
#include "trackmpc/core/timer.hpp"
#include "trackmpc/core/types.hpp"
#include "trackmpc/core/version.hpp"
