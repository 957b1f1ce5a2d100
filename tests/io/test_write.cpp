// Atomic writing, CSV traces and JSON summaries.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "trackmpc/core/error.hpp"
#include "trackmpc/io.hpp"

namespace fs = std::filesystem;
using namespace trackmpc;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("trackmpc_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::ostringstream os;
  os << f.rdbuf();
  return os.str();
}

std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

sim::Trace small_trace() {
  sim::Trace t(3, 2, 1, 1);
  for (Index k = 0; k < 3; ++k) {
    t.time(k) = static_cast<double>(k) * 0.1;
    t.x.row(k) << 1.0 / 3.0 + k, -2.0;
    t.u(k, 0) = 0.25;
    t.y(k, 0) = t.x(k, 0);
    t.r(k, 0) = 1.0;
    t.r_a(k, 0) = 0.5;
    t.status[static_cast<std::size_t>(k)] = k == 1 ? Status::PrimalInfeasible : Status::Optimal;
    t.cost(k) = 2.0;
    t.solve_time_us(k) = 10.0 * static_cast<double>(k + 1);
  }
  t.rows = 3;
  return t;
}

}  // namespace

TEST(WriteAtomic, WritesAndReplaces) {
  const fs::path dir = fresh_dir("atomic");
  io::write_text_atomic(dir / "a.txt", "first");
  EXPECT_EQ(slurp(dir / "a.txt"), "first");
  io::write_text_atomic(dir / "a.txt", std::string(100000, 'z'));
  EXPECT_EQ(slurp(dir / "a.txt").size(), 100000u);
  EXPECT_EQ(entries(dir), 1u);  // no temporary file left behind
  fs::remove_all(dir);
}

TEST(WriteAtomic, FailingWriteLeavesNoFile) {
  const fs::path dir = fresh_dir("atomic_fail");
  // Directory missing: nothing is created anywhere.
  EXPECT_THROW(io::write_text_atomic(dir / "missing" / "a.txt", "x"), Error);
  EXPECT_FALSE(fs::exists(dir / "missing"));
  // The destination is a non-empty directory: the rename fails; the temporary is removed and
  // the destination untouched.
  fs::create_directories(dir / "busy" / "inside");
  try {
    io::write_text_atomic(dir / "busy", "x");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("busy"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(dir / "busy" / "inside"));
  EXPECT_EQ(entries(dir), 1u);
  // An existing file survives a failed replacement intact.
  io::write_text_atomic(dir / "keep.txt", "old");
  fs::permissions(dir, fs::perms::owner_read | fs::perms::owner_exec);
  const bool can_write_anyway = ::access(dir.c_str(), W_OK) == 0;  // e.g. running as root
  if (!can_write_anyway) {
    EXPECT_THROW(io::write_text_atomic(dir / "keep.txt", "new"), Error);
    EXPECT_EQ(slurp(dir / "keep.txt"), "old");
  }
  fs::permissions(dir, fs::perms::owner_all);
  EXPECT_EQ(entries(dir), 2u);
  fs::remove_all(dir);
}

TEST(WriteAtomic, WriteTraceIntoMissingDirectoryThrows) {
  const fs::path dir = fresh_dir("trace_fail");
  EXPECT_THROW(io::write_trace_csv(dir / "nope" / "trace.csv", small_trace()), Error);
  EXPECT_EQ(entries(dir), 0u);
  fs::remove_all(dir);
}

// A folder's entries (names only), sorted.
std::vector<std::string> names(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

// Issue 16: figures of an earlier run stayed beside new results, a kill left temporaries behind
// for ever, a kill between two renames mixed two runs. The folder is now replaced as a whole.
TEST(WriteDirectoryAtomic, ReplacesTheEarlierRunAsAWhole) {
  const fs::path root = fresh_dir("write_dir");
  const fs::path dir = root / "run";
  fs::create_directories(dir);
  io::write_text_atomic(dir / "summary.json", "{\"old\": 1}\n");
  io::write_text_atomic(dir / "fig_old.png", "png");
  // A temporary of a process that no longer runs (pid 2^22 + 1 is above Linux's pid_max
  // default), and one of this process, which must stay.
  const fs::path stale = root / ".run.tmp-4194305-0";
  fs::create_directories(stale);
  io::write_text_atomic(stale / "trace.csv", "half");
  const fs::path mine = root / (".run.tmp-" + std::to_string(::getpid()) + "-999");
  fs::create_directories(mine);
  io::write_directory_atomic(dir, [](const fs::path& tmp) {
    EXPECT_FALSE(fs::exists(tmp / "summary.json"));
    io::write_text_atomic(tmp / "summary.json", "{\"new\": 1}\n");
    io::write_text_atomic(tmp / "trace.csv", "t\n");
  });
  EXPECT_EQ(names(dir), (std::vector<std::string>{"summary.json", "trace.csv"}));
  EXPECT_EQ(slurp(dir / "summary.json"), "{\"new\": 1}\n");
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(mine));
  fs::remove_all(mine);
  EXPECT_EQ(names(root), (std::vector<std::string>{"run"}));
}

TEST(WriteDirectoryAtomic, AFailedFillLeavesTheFolderAsItWas) {
  const fs::path root = fresh_dir("write_dir_fail");
  const fs::path dir = root / "run";
  fs::create_directories(dir);
  io::write_text_atomic(dir / "summary.json", "{}\n");
  EXPECT_THROW(io::write_directory_atomic(dir,
                                          [](const fs::path& tmp) {
                                            io::write_text_atomic(tmp / "trace.csv", "half");
                                            throw Error("disk full");
                                          }),
               Error);
  EXPECT_EQ(names(dir), (std::vector<std::string>{"summary.json"}));
  EXPECT_EQ(names(root), (std::vector<std::string>{"run"}));
  // A new folder that fails is not created at all.
  EXPECT_THROW(io::write_directory_atomic(root / "new", [](const fs::path&) { throw Error("no"); }),
               Error);
  EXPECT_FALSE(fs::exists(root / "new"));
}

TEST(WriteDirectoryAtomic, RefusesAFolderThatIsNoResult) {
  const fs::path root = fresh_dir("write_dir_refuse");
  io::write_text_atomic(root / "notes.txt", "mine");
  try {
    io::write_directory_atomic(root, [](const fs::path&) {});
    ADD_FAILURE() << "no Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("is not an earlier result"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(slurp(root / "notes.txt"), "mine");
  io::write_text_atomic(root / "file", "x");
  EXPECT_THROW(io::write_directory_atomic(root / "file", [](const fs::path&) {}), Error);
  EXPECT_THROW(io::write_directory_atomic(".", [](const fs::path&) {}), Error);
}

TEST(TraceCsv, HeaderRowsAndExactNumbers) {
  const std::string csv = io::trace_csv(small_trace());
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,x1,x2,u1,y1,r1,ra1,status,cost,solve_time_us");
  int rows = 0;
  std::string first;
  while (std::getline(in, line)) {
    if (rows == 0) first = line;
    if (rows == 1) {
      EXPECT_NE(line.find(",primal infeasible,"), std::string::npos) << line;
    }
    ++rows;
  }
  EXPECT_EQ(rows, 3);
  // 1/3 round-trips exactly.
  const std::string x1 =
      first.substr(first.find(',') + 1, first.find(',', 2) - first.find(',') - 1);
  EXPECT_EQ(std::stod(x1), 1.0 / 3.0);
}

TEST(TraceStatistics, CountsAndViolation) {
  mpc::Constraints c;
  c.x_min = Vector::Constant(2, -5);
  c.x_max = Vector::Constant(2, 2.0);  // x1 = 2 + 1/3 at k = 2 violates by 1/3
  c.u_min = Vector::Constant(1, -0.3);
  c.u_max = Vector::Constant(1, 0.3);
  const io::TraceStatistics s = io::trace_statistics(small_trace(), c);
  EXPECT_EQ(s.steps, 3);
  EXPECT_EQ(s.failed_steps, 1);
  EXPECT_NEAR(s.max_constraint_violation, 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(s.final_tracking_error, 2.0 + 1.0 / 3.0 - 1.0, 1e-15);
  EXPECT_DOUBLE_EQ(s.solve_time_median_us, 20.0);
  EXPECT_DOUBLE_EQ(s.solve_time_max_us, 30.0);
  c.x_min = Vector::Constant(3, -5);
  EXPECT_THROW(io::trace_statistics(small_trace(), c), DimensionError);
}

TEST(SummaryJson, SettingsAsUnderstood) {
  const io::Scenario s =
      io::load_scenario(fs::path(TRACKMPC_SOURCE_DIR) / "examples/fig2_mpc_for_tracking.yaml");
  const fs::path dir = fresh_dir("summary");
  io::TraceStatistics st;
  st.steps = 60;
  io::write_summary_json(dir / "summary.json", s, st, R"({"controller_info": {"n_theta": 2}})");
  const nlohmann::json j = nlohmann::json::parse(slurp(dir / "summary.json"));
  EXPECT_EQ(j["kind"], "closed_loop");
  EXPECT_EQ(j["scenario"]["controller"]["kind"], "mpc_for_tracking");
  EXPECT_EQ(j["scenario"]["controller"]["N"], 3);
  EXPECT_EQ(j["scenario"]["model"]["A"][0][1], 1.0);
  EXPECT_EQ(j["scenario"]["reference"]["steps"][1]["value"][0], -2.0);
  EXPECT_EQ(j["statistics"]["steps"], 60);
  EXPECT_EQ(j["controller_info"]["n_theta"], 2);
  EXPECT_EQ(j["dimensions"]["ny"], 1);
  EXPECT_THROW(io::write_summary_json(dir / "s2.json", s, st, "[1]"), InvalidArgument);
  EXPECT_FALSE(fs::exists(dir / "s2.json"));
  fs::remove_all(dir);
}
