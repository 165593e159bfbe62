#pragma once
// voxel::RankGroup over MPI_COMM_WORLD (Open MPI from Debian): sums by MPI_Allreduce, ray
// exchange pairwise by non-blocking sends and receives and the gather by MPI_Send/MPI_Recv, each in
// pieces of at most 1 GiB (MPI counts are int).
#include "voxel/ranks.hpp"

namespace umbra::mpi {

class MpiRankGroup final : public voxel::RankGroup {
 public:
  MpiRankGroup();  // after MPI_Init
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void sum(std::span<std::uint64_t> values) override;
  std::vector<std::string> exchange(const std::vector<std::string>& parts) override;
  std::vector<std::string> gather(const std::string& bytes) override;
  std::uint64_t bytes_sent() const override { return bytes_sent_; }

 private:
  int rank_ = 0, size_ = 1;
  std::uint64_t bytes_sent_ = 0;
};

}  // namespace umbra::mpi
