#pragma once
// The result of `effort eval edit` (issue 25; run by framework/eval/edit_protocol.h): test clips
// edited one region at a time (a scale of the region's own effort, the other regions' latent
// groups kept), scored on whether the edited region got what was asked and whether the rest
// stayed as it was: the edited region's relative error (goal: peak within 15 %, collective within
// 25 %), the untouched joints' mean distance from the input beyond the VAE's own reconstruction
// error (goal: 2 cm), and foot skating against the reconstruction's (goal: at most 10 % more).
#include <string>
#include <vector>

#include "framework/core/json_fwd.h"

namespace effort {

/// The scores of the edits of one region (or of all, for the summary).
struct EditScores {
  std::string region;
  int edits = 0;
  double peak_error = 0, collective_error = 0;    // mean |measured / asked - 1| of the edited region
  double peak_within = 0, collective_within = 0;  // share of edits within 15 % / 25 %
  double untouched_m = 0, reconstruction_m = 0;   // mean distance of the other regions' joints from the input
  double excess_m = 0;                            // untouched_m - reconstruction_m
  // The same for the joints' positions relative to the root in each frame (the pose without
  // the path: what an edit of the root or spine cannot leave in place in world space).
  double untouched_local_m = 0, reconstruction_local_m = 0, excess_local_m = 0;
  double skate = 0, reconstruction_skate = 0;  // mean foot skating, m/frame
  // The plausibility of the same motions besides skating: how far the lowest foot joint is more
  // than 5 cm above the floor (m, mean over frames), and jerk (m/s^3): what a skating bound
  // could trade skating for.
  double floating = 0, reconstruction_floating = 0, jerk = 0, reconstruction_jerk = 0;
  // The VAE's reconstruction of the input against the input's own effort, for the edited region:
  // how far the motion an edit starts from already is (an edit cannot be finer than its VAE).
  double reconstruction_peak_error = 0, reconstruction_collective_error = 0;
  double reconstruction_peak_within = 0, reconstruction_collective_within = 0;
  Json to_json() const;
};

/// One edit, as measured.
struct EditRecord {
  std::string clip, region;
  int seed = 0;
  double peak_asked = 0, peak_got = 0, collective_asked = 0, collective_got = 0, input_peak = 0, input_collective = 0;
  double untouched_m = 0, reconstruction_m = 0, untouched_local_m = 0, reconstruction_local_m = 0;
  double reconstruction_peak = 0, reconstruction_collective = 0;  // the edited region in the VAE's reconstruction
  double skate = 0, reconstruction_skate = 0;                     // foot skating of the edit and of the reconstruction
  double floating = 0, reconstruction_floating = 0, jerk = 0, reconstruction_jerk = 0;  // as EditScores'
};

/// Absolute transfers of each clip's effort onto the next clip's caption: every region's error.
struct TransferScores {
  int transfers = 0, regions = 0;                 // transfers, and region results over them
  double peak_error = 0, collective_error = 0;    // mean |measured / asked - 1| over regions
  double peak_within = 0, collective_within = 0;  // share of region results within 15 % / 25 %
  Json to_json() const;
};

struct EditEval {
  std::string split;
  TransferScores transfer;
  int clips = 0, steps = 0, seeds = 0;
  double scale = 0, strength = 0;
  bool keep_unnamed = true;
  std::vector<EditRecord> edits;
  std::vector<EditScores> per_region;
  EditScores all;
  Json to_json() const;
};

/// |got / asked - 1|: how far a delivered effort is from the one asked (no floor: a region asked
/// almost nothing scores its whole miss).
double relative_error(double got, double asked);

/// Sums edits into scores.
class EditTally {
 public:
  static constexpr double kPeakBound = 0.15, kCollectiveBound = 0.25;
  void add(const EditRecord& e);
  /// The means (and the share within the bounds) of what was added, named `region`.
  EditScores mean(const std::string& region) const;

 private:
  EditScores sum_;
};

}  // namespace effort
