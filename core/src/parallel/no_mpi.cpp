// A build without MPI: hydrosph-solve runs as one rank.
#include "hydrosph/comm.h"

namespace hydrosph {

std::unique_ptr<Comm> make_mpi_comm(int*, char***) { return nullptr; }
bool mpi_built() { return false; }

}  // namespace hydrosph
