#pragma once
// The umbrella header: every public layer of trackmpc.
#include "trackmpc/core.hpp"
#include "trackmpc/model.hpp"
#include "trackmpc/sets.hpp"
#include "trackmpc/qp.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/estimation.hpp"
#include "trackmpc/multicopter.hpp"
#include "trackmpc/sim.hpp"
#include "trackmpc/io.hpp"
