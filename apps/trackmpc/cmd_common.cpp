#include "cmd_common.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <iostream>
#include <new>

#include "trackmpc/core/error.hpp"
#include "trackmpc/io/scenario.hpp"

namespace trackmpc::apps {

int guarded(const char* command, const std::function<int()>& body) {
  try {
    return body();
  } catch (const io::SetUpError& e) {
    // A valid file whose controller, estimator or plant the library rejects, located at the key.
    std::cerr << "trackmpc " << command << ": error: " << e.what() << "\n";
    return kExitSetupFailed;
  } catch (const ParseError& e) {
    std::cerr << "trackmpc " << command << ": error: " << e.what() << "\n";
    return kExitBadFile;
  } catch (const Error& e) {
    // InvalidArgument / NumericalError / InfeasibleError while setting up; write errors are
    // reported by the commands themselves with kExitWriteFailed.
    std::cerr << "trackmpc " << command << ": error: " << e.what() << "\n";
    return kExitSetupFailed;
  } catch (const std::bad_alloc&) {
    // Not a bare "std::bad_alloc": what ran out and what to do (the condensed QP's size is
    // bounded at set-up, docs/mpc.md "Sizes", but the machine may have less than that bound).
    std::cerr << "trackmpc " << command
              << ": error: out of memory: the problem needs more memory than this process may "
                 "use; shorten the horizon N or the duration, or use fewer constraints\n";
    return kExitSetupFailed;
  } catch (const std::exception& e) {
    std::cerr << "trackmpc " << command << ": error: " << e.what() << "\n";
    return kExitSetupFailed;
  }
}

void expect_file_kind(const std::string& file, io::FileKind want, const char* command) {
  const io::FileKind kind = io::file_kind(file);
  if (kind == want) return;
  const char* what = kind == io::FileKind::Plan     ? "a plan file (trackmpc plan or run runs it)"
                     : kind == io::FileKind::Flight ? "a flight file (kind: flight; trackmpc run "
                                                      "flies it)"
                                                    : "a closed-loop scenario (no plan kind; "
                                                      "trackmpc run runs it)";
  const char* takes = want == io::FileKind::Plan ? "a plan file (kind: primitive, waypoints or "
                                                   "replanning)"
                                                 : "a closed-loop scenario";
  throw ParseError(
      file, 1, 1,
      std::string("this looks like ") + what + "; trackmpc " + command + " takes " + takes);
}

bool stderr_is_terminal() {
  return ::isatty(STDERR_FILENO) == 1;
}

ProgressBar::ProgressBar(std::string label, bool enabled)
    : label_(std::move(label)), enabled_(enabled) {
  if (enabled_) {
    scope_ = std::make_unique<ProgressScope>([this](const std::string& line) { status(line); });
  }
}

ProgressBar::~ProgressBar() {
  finish();
}

void ProgressBar::update(long done, long total) {
  if (!enabled_ || total <= 0) return;
  const int permille = static_cast<int>(1000 * done / total);
  if (permille / 5 == last_permille_ / 5 && done != total) return;  // redraw every 0.5 %
  last_permille_ = permille;
  constexpr int width = 30;
  const int filled = permille * width / 1000;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(width - filled), '.');
  std::fprintf(stderr, "\r%s [%s] %ld/%ld\033[K", label_.c_str(), bar.c_str(), done, total);
  std::fflush(stderr);
  drawn_ = true;
  status_only_ = false;
}

// The terminal's width (80 when unknown): a status line longer than it would wrap, and the
// carriage return would then redraw only its last row.
static std::size_t terminal_columns() {
  winsize w{};
  if (::ioctl(STDERR_FILENO, TIOCGWINSZ, &w) == 0 && w.ws_col >= 20) return w.ws_col;
  return 80;
}

void ProgressBar::status(const std::string& text) {
  if (!enabled_) return;
  std::string line = label_ + ": " + text + " ...";
  const std::size_t width = terminal_columns() - 1;
  if (line.size() > width) line = "..." + line.substr(line.size() - (width - 3));  // the detail
  std::fprintf(stderr, "\r%s\033[K", line.c_str());
  std::fflush(stderr);
  drawn_ = true;
  status_only_ = true;
}

void ProgressBar::finish() {
  if (drawn_) {
    std::fprintf(stderr, status_only_ ? "\r\033[K" : "\n");  // a status line is erased
    std::fflush(stderr);
    drawn_ = false;
  }
}

}  // namespace trackmpc::apps
