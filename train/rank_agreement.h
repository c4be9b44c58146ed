// The start-up agreement of a data-parallel run: every rank states facts
// (its options, its data file's SHA-256 and size, the checkpoint it starts
// from, ...) by name, and all ranks compare them; any difference is one
// error, the same on every rank, naming the fact and each rank's value:
// "ranks disagree on --lr: rank 0 has 0.015, rank 1 has 0.01".
//
// Who may call it: the trainer, tests. Every rank must call it at the same
// point (it is a collective).
#ifndef MUGL_TRAIN_RANK_AGREEMENT_H_
#define MUGL_TRAIN_RANK_AGREEMENT_H_

#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "train/distributed.h"

namespace mugl {

using RankFacts = std::vector<std::pair<std::string, std::string>>;

// OK if every rank has the same facts (same names, same values); else
// InvalidArgument listing every disagreement (a fact one rank lacks shows
// as "(none)").
absl::Status CheckRanksAgree(ProcessGroup& group, const RankFacts& facts);

// The comparison alone, on every rank's facts by rank (tests).
absl::Status CompareRankFacts(const std::vector<RankFacts>& by_rank);

}  // namespace mugl

#endif  // MUGL_TRAIN_RANK_AGREEMENT_H_
