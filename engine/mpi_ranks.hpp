#pragma once
// The ranks of a `mpirun ... rehabopt batch` (Open MPI): who this process is, and short text
// messages between ranks. MPI is started only under mpirun and only by the command that uses
// it; a build without MPI (REHABOPT_WITH_MPI=OFF) still recognises mpirun from its
// environment and says how to enable it.
#include <optional>
#include <stdexcept>
#include <string>

namespace rehabopt {

// A build without MPI asked to use it.
class MpiUnavailableError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// How many ranks mpirun (or another MPI launcher) started, read from the environment
// without calling MPI: 0 when this process was not started by one.
int LaunchedRanks();

bool MpiBuiltIn();

// A pause between two looks for messages (or ended children): 2 ms, cut short by a signal.
void PauseBetweenPolls();
// What to do to get MPI, for error messages.
const char* HowToEnableMpi();

class MpiRanks {
 public:
  MpiRanks();  // MPI_Init; throws MpiUnavailableError in a build without MPI
  ~MpiRanks();  // MPI_Finalize
  MpiRanks(const MpiRanks&) = delete;
  MpiRanks& operator=(const MpiRanks&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  int ranks_on_host() const { return ranks_on_host_; }  // this one included
  const std::string& host() const { return host_; }

  struct Message {
    int from = 0;
    int tag = 0;
    std::string text;
  };
  void Send(int to, int tag, const std::string& text);
  // A message that has arrived, without waiting; none when nothing has.
  std::optional<Message> Poll();
  // Ends every rank of the job (MPI_Abort): for a rank that cannot go on.
  [[noreturn]] void Abort(int exit_code);

 private:
  int rank_ = 0, size_ = 1, ranks_on_host_ = 1;
  std::string host_;
};

}  // namespace rehabopt
