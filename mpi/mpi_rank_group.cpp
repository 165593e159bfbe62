#include "mpi/mpi_rank_group.hpp"

#include <mpi.h>

#include <algorithm>

namespace umbra::mpi {
namespace {

constexpr std::size_t kPiece = std::size_t{1} << 30;  // bytes per MPI call
constexpr int kSizeTag = 1, kDataTag = 2;

void send_bytes(const std::string& bytes, int to) {
  const std::uint64_t n = bytes.size();
  MPI_Send(&n, 1, MPI_UINT64_T, to, kSizeTag, MPI_COMM_WORLD);
  for (std::size_t o = 0; o < bytes.size(); o += kPiece)
    MPI_Send(bytes.data() + o, static_cast<int>(std::min(kPiece, bytes.size() - o)), MPI_BYTE, to,
             kDataTag, MPI_COMM_WORLD);
}

std::string receive_bytes(int from) {
  std::uint64_t n = 0;
  MPI_Recv(&n, 1, MPI_UINT64_T, from, kSizeTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  std::string bytes(n, '\0');
  for (std::size_t o = 0; o < bytes.size(); o += kPiece)
    MPI_Recv(bytes.data() + o, static_cast<int>(std::min(kPiece, bytes.size() - o)), MPI_BYTE, from,
             kDataTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return bytes;
}

}  // namespace

MpiRankGroup::MpiRankGroup() {
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

void MpiRankGroup::sum(std::span<std::uint64_t> values) {
  if (size_ == 1) return;
  constexpr std::size_t kCount = kPiece / sizeof(std::uint64_t);
  for (std::size_t o = 0; o < values.size(); o += kCount)
    MPI_Allreduce(MPI_IN_PLACE, values.data() + o,
                  static_cast<int>(std::min(kCount, values.size() - o)), MPI_UINT64_T, MPI_SUM,
                  MPI_COMM_WORLD);
  // A reduction sends about twice the array per rank (reduce-scatter, then all-gather).
  bytes_sent_ += 2 * values.size_bytes() * static_cast<std::uint64_t>(size_ - 1) /
                 static_cast<std::uint64_t>(size_);
}

std::vector<std::string> MpiRankGroup::exchange(const std::vector<std::string>& parts) {
  std::vector<std::string> received(static_cast<std::size_t>(size_));
  received[static_cast<std::size_t>(rank_)] = parts[static_cast<std::size_t>(rank_)];
  // Step d: send to rank + d while receiving from rank - d (no two ranks wait on each other).
  for (int d = 1; d < size_; ++d) {
    const int to = (rank_ + d) % size_, from = (rank_ - d + size_) % size_;
    const std::string& out = parts[static_cast<std::size_t>(to)];
    std::string& in = received[static_cast<std::size_t>(from)];
    std::uint64_t out_size = out.size(), in_size = 0;
    MPI_Sendrecv(&out_size, 1, MPI_UINT64_T, to, kSizeTag, &in_size, 1, MPI_UINT64_T, from,
                 kSizeTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    in.assign(in_size, '\0');
    std::vector<MPI_Request> requests;
    for (std::size_t o = 0; o < in.size(); o += kPiece)
      MPI_Irecv(in.data() + o, static_cast<int>(std::min(kPiece, in.size() - o)), MPI_BYTE, from,
                kDataTag, MPI_COMM_WORLD, &requests.emplace_back());
    for (std::size_t o = 0; o < out.size(); o += kPiece)
      MPI_Isend(out.data() + o, static_cast<int>(std::min(kPiece, out.size() - o)), MPI_BYTE, to,
                kDataTag, MPI_COMM_WORLD, &requests.emplace_back());
    MPI_Waitall(static_cast<int>(requests.size()), requests.data(), MPI_STATUSES_IGNORE);
    bytes_sent_ += out.size();
  }
  return received;
}

std::vector<std::string> MpiRankGroup::gather(const std::string& bytes) {
  if (rank_ != 0) {
    send_bytes(bytes, 0);
    bytes_sent_ += bytes.size();
    return {};
  }
  std::vector<std::string> all(static_cast<std::size_t>(size_));
  all[0] = bytes;
  for (int k = 1; k < size_; ++k) all[static_cast<std::size_t>(k)] = receive_bytes(k);
  return all;
}

}  // namespace umbra::mpi
