// results.h5 (docs/formats.md): written under results.h5.part, renamed when complete.
#pragma once

#include <string>
#include <vector>

#include "hydrosph/solver.h"
#include "io/h5.h"

namespace hydrosph {

class ResultsWriter {
 public:
  ResultsWriter(const std::string& final_path, const Case& c, const Solver& s);
  // Reopens the partial file of an interrupted run and drops what lies after the restart
  // point, so that the finished file equals an uninterrupted run's.
  ResultsWriter(const std::string& final_path, const Case& c, long long probe_rows,
                long long frames);
  ~ResultsWriter();
  void write_frame(const HostState& s, double time, long long step);
  void write_sample(const ProbeSample& p, double wall_time);
  // Summary attributes, XDMF beside it, rename .part -> final.
  void finish(const RunSummary& r);
  // Keeps what was written as <final>.failed and says why.
  void fail(const std::string& why);
  long long probe_rows() const { return rows_; }
  long long frames() const { return frames_; }
  std::string part_path() const { return final_ + ".part"; }

 private:
  void write_xdmf(const std::string& xdmf_path, const std::string& h5_name);
  std::string final_;
  const Case& case_;
  h5::Handle file_;
  long long rows_ = 0, frames_ = 0;
  std::vector<double> frame_times_;
  std::vector<size_t> frame_sizes_;
  double prev_time_ = 0;              // time and section volumes of the last sample,
  std::vector<double> prev_volume_;   // for the discharge over the next interval
  bool done_ = false;
};

void write_checkpoint(const std::string& path, const Case& c, const HostState& s,
                      const SolverClock& k, long long probe_rows, long long frames,
                      double next_probe, double next_frame, double next_checkpoint,
                      const std::string& backend, int ranks);

struct CheckpointData {
  HostState state;
  SolverClock clock;
  long long probe_rows = 0, frames = 0;
  double next_probe = 0, next_frame = 0, next_checkpoint = 0;
  std::string backend;
  int ranks = 1;
};
CheckpointData read_checkpoint(const std::string& path, const Case& c);

}  // namespace hydrosph
