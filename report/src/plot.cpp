// gnuplot runner (plot.hpp).
#include "colibri/report/plot.hpp"

#include <cstdio>
#include <stdexcept>
#include <string>

namespace colibri::report {

void run_gnuplot(const std::filesystem::path& script) {
  const std::string cmd = "gnuplot '" + script.string() + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("cannot run gnuplot (install gnuplot-nox)");
  std::string msg;
  char buf[256];
  while (std::fgets(buf, sizeof buf, p)) msg += buf;
  const int rc = pclose(p);
  if (rc != 0) throw std::runtime_error("gnuplot failed (install gnuplot-nox): " + msg.substr(0, 200));
}

}  // namespace colibri::report
