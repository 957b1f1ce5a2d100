#pragma once
// The umbrella header: every public layer of trackmpc.
#include "trackmpc/core.hpp"
#include "trackmpc/estimation.hpp"
#include "trackmpc/io.hpp"
#include "trackmpc/model.hpp"
#include "trackmpc/mpc.hpp"
#include "trackmpc/multicopter.hpp"
#include "trackmpc/qp.hpp"
#include "trackmpc/sets.hpp"
#include "trackmpc/sim.hpp"
