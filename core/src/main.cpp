// hydrosph-solve: runs a case.h5 on the GPU (CUDA) or the CPU (OpenMP).
//   hydrosph-solve CASE.h5 [-o results.h5] [--backend auto|cpu|cuda] [--device N]
//                  [--restart checkpoint.h5] [--check] [--quiet] [--threads N] [--max-steps N]
// Exit codes: 0 done, 2 bad input, 3 blow-up, 4 resources (memory, device), 1 other.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "hydrosph/solver.h"

using namespace hydrosph;

namespace {

void usage(FILE* f) {
  std::fputs(
      "usage: hydrosph-solve CASE.h5 [-o RESULTS.h5] [--backend auto|cpu|cuda] [--device N]\n"
      "                      [--restart CHECKPOINT.h5] [--check] [--quiet] [--threads N]\n"
      "                      [--max-steps N]\n"
      "  -o, --output      results file (default: results.h5 beside the case); results.xdmf\n"
      "                    and checkpoint.h5 are written beside it\n"
      "  --backend         auto (CUDA if a GPU is present, else CPU), cpu or cuda\n"
      "  --restart         continue from a checkpoint, bit-identical to an uninterrupted run\n"
      "  --check           validate the case and exit (0 valid, 2 invalid)\n"
      "  --max-steps N     stop after N steps (smoke runs)\n"
      "  --features        print the optional features of this build and exit\n"
      "exit codes: 0 done, 2 bad input, 3 blow-up, 4 out of memory / no device, 1 other\n",
      f);
}

long long parse_int(const std::string& opt, const char* v) {
  char* end = nullptr;
  const long long x = std::strtoll(v, &end, 10);
  if (!end || *end) throw InputError(opt + ": expected an integer, got '" + std::string(v) + "'");
  return x;
}

}  // namespace

int main(int argc, char** argv) {
  std::string case_path, output, backend = "auto", restart;
  bool check = false;
  RunOptions ro;
  SolverOptions so;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> const char* {
        if (i + 1 >= argc) throw InputError(a + ": expected a value");
        return argv[++i];
      };
      if (a == "-h" || a == "--help") {
        usage(stdout);
        return 0;
      } else if (a == "--features") {
        // Optional features this build provides (workflows check a study's needs against
        // it). Not yet: moving_bodies mpi.
        std::printf("lj_planes lj_boundary_particles sps_turbulence inlets outlets flow_sections%s\n",
                    cuda_available() ? " cuda" : "");
        return 0;
      } else if (a == "--version") {
        std::printf("hydrosph-solve %s\n", code_version().c_str());
        return 0;
      } else if (a == "-o" || a == "--output") output = value();
      else if (a == "--backend") backend = value();
      else if (a == "--device") so.device = int(parse_int(a, value()));
      else if (a == "--threads") so.threads = int(parse_int(a, value()));
      else if (a == "--restart") restart = value();
      else if (a == "--max-steps") ro.max_steps = parse_int(a, value());
      else if (a == "--check") check = true;
      else if (a == "--quiet") ro.quiet = true;
      else if (!a.empty() && a[0] == '-') throw InputError("unknown option " + a + " (see --help)");
      else if (case_path.empty()) case_path = a;
      else throw InputError("more than one case file given ('" + case_path + "', '" + a + "')");
    }
    if (case_path.empty()) {
      usage(stderr);
      return 2;
    }
    Case c = read_case(case_path);
    if (check) {
      std::printf("%s: valid (%zu particles, dimension %d)\n", case_path.c_str(), c.particles.size(),
                  c.config.dimension);
      return 0;
    }
    if (output.empty())
      output = (std::filesystem::path(case_path).parent_path() / "results.h5").string();
    ro.results_path = output;
    ro.restart_path = restart;
    auto solver = make_solver(c, backend, so);
    run_case(c, *solver, ro);
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "hydrosph-solve: error: %s\n", e.what());
    return 2;
  } catch (const BlowUpError& e) {
    std::fprintf(stderr, "hydrosph-solve: %s\n", e.what());
    return 3;
  } catch (const ResourceError& e) {
    std::fprintf(stderr, "hydrosph-solve: error: %s\n", e.what());
    return 4;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hydrosph-solve: internal error: %s\n", e.what());
    return 1;
  }
}
