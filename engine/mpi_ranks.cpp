#include "engine/mpi_ranks.hpp"

#include <cstdlib>
#include <ctime>
#include <limits>

#if REHABOPT_HAVE_MPI
#include <mpi.h>
#endif

namespace rehabopt {

int LaunchedRanks() {
  // Open MPI, then the PMI variables of MPICH and Slurm's srun.
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"}) {
    if (const char* v = std::getenv(name)) {
      const int n = std::atoi(v);
      if (n > 0) return n;
    }
  }
  return 0;
}

void PauseBetweenPolls() {
  const timespec pause{0, 2'000'000};
  nanosleep(&pause, nullptr);
}

const char* HowToEnableMpi() {
  return "this rehabopt was built without MPI: install Open MPI (Debian: libopenmpi-dev openmpi-bin) and "
         "configure with -DREHABOPT_WITH_MPI=ON";
}

#if REHABOPT_HAVE_MPI

// Every call goes through MPI's profiling names (PMPI_): the sequential MUMPS that Ipopt
// links (libdmumps_seq) defines dummy MPI_Init, MPI_Comm_rank and MPI_Finalize, which the
// dynamic linker would otherwise pick over Open MPI's.

bool MpiBuiltIn() { return true; }

MpiRanks::MpiRanks() {
  PMPI_Init(nullptr, nullptr);
  PMPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  PMPI_Comm_size(MPI_COMM_WORLD, &size_);
  MPI_Comm host_comm;  // the ranks that share this node's memory: this host's
  PMPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &host_comm);
  PMPI_Comm_size(host_comm, &ranks_on_host_);
  PMPI_Comm_free(&host_comm);
  char name[MPI_MAX_PROCESSOR_NAME];
  int length = 0;
  PMPI_Get_processor_name(name, &length);
  host_.assign(name, static_cast<std::size_t>(length));
}

MpiRanks::~MpiRanks() { PMPI_Finalize(); }

void MpiRanks::Send(int to, int tag, const std::string& text) {
  if (text.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw std::length_error("MPI message too long");
  }
  PMPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD);
}

std::optional<MpiRanks::Message> MpiRanks::Poll() {
  int waiting = 0;
  MPI_Status status;
  PMPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &waiting, &status);
  if (!waiting) return std::nullopt;
  int length = 0;
  PMPI_Get_count(&status, MPI_CHAR, &length);
  Message m{status.MPI_SOURCE, status.MPI_TAG, std::string(static_cast<std::size_t>(length), '\0')};
  PMPI_Recv(m.text.data(), length, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return m;
}

void MpiRanks::Abort(int exit_code) {
  PMPI_Abort(MPI_COMM_WORLD, exit_code);
  std::exit(exit_code);
}

#else

bool MpiBuiltIn() { return false; }

MpiRanks::MpiRanks() { throw MpiUnavailableError(HowToEnableMpi()); }
MpiRanks::~MpiRanks() = default;
void MpiRanks::Send(int, int, const std::string&) {}
std::optional<MpiRanks::Message> MpiRanks::Poll() { return std::nullopt; }
void MpiRanks::Abort(int exit_code) { std::exit(exit_code); }

#endif

}  // namespace rehabopt
