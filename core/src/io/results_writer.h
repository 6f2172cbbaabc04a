// results.h5 (docs/formats.md): written under results.h5.part, renamed when complete.
#pragma once

#include <string>
#include <vector>

#include "hydrosph/solver.h"
#include "io/h5.h"

namespace hydrosph {

// Under MPI (several ranks) every rank holds one: each writes its own particles of every
// frame to <stem>.rankNNNN.h5 beside results.h5 (results schema version 2), and rank 0
// also writes results.h5 itself (root attributes, /config, /probes, /diagnostics and a
// per-frame index of the rows in each rank file). Measured faster than gathering the
// frames to rank 0 (docs/benchmarks.md, "Output under MPI"). On one rank results.h5
// holds the frames itself (schema version 1), as before.
class ResultsWriter {
 public:
  ResultsWriter(const std::string& final_path, const Case& c, Solver& s);
  // Reopens the partial file(s) of an interrupted run and drops what lies after the
  // restart point, so that the finished files equal an uninterrupted run's.
  ResultsWriter(const std::string& final_path, const Case& c, Comm& comm, long long probe_rows,
                long long frames);
  ~ResultsWriter();
  // Under MPI collective: `s` is this rank's own rows (Solver::download_owned).
  void write_frame(const HostState& s, double time, long long step);
  // Rank 0 only (the probes are reduced to it).
  void write_sample(const ProbeSample& p, double wall_time);
  // Summary attributes, XDMF beside it, rename .part -> final (collective under MPI:
  // results.h5 appears only once every rank file is complete).
  void finish(const RunSummary& r);
  // Keeps what was written as <final>.failed and says why.
  void fail(const std::string& why);
  long long probe_rows() const { return rows_; }
  long long frames() const { return frames_; }
  std::string part_path() const { return final_ + ".part"; }
  // <dir>/<stem>.rankNNNN.h5 for results <dir>/<stem>.h5 (docs/formats.md).
  static std::string rank_file_path(const std::string& final_path, int rank);

 private:
  bool root() const { return rank_ == 0; }
  void open_rank_file_for_restart(long long frames);
  void write_xdmf(const std::string& xdmf_path, const std::string& h5_name);
  std::string final_;
  const Case& case_;
  Comm* comm_ = nullptr;
  int rank_ = 0, ranks_ = 1;
  bool multi_ = false;
  h5::Handle file_;       // results.h5.part (rank 0)
  h5::Handle rank_file_;  // this rank's <stem>.rankNNNN.h5.part (several ranks)
  std::string rank_final_;
  long long rows_ = 0, frames_ = 0;
  std::vector<double> frame_times_;
  std::vector<size_t> frame_sizes_;                    // one rank: rows of each frame
  std::vector<std::vector<long long>> frame_rank_rows_;  // several: rows per rank file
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
