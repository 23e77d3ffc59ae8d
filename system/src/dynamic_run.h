// Internal: the dataset runner's view of the dynamic-scene stage (docs/dynamic.md): per-frame
// reports summed into a DynamicRunSummary, debug images every debug_every frames, the
// summary.json block.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cairn/frontend/dynamic_filter.h"
#include "cairn/frontend/tracker.h"
#include "cairn/system/dataset_runner.h"

namespace cairn::system {

class DynamicCollector {
 public:
  // `output_dir`: where dynamic_debug/ goes (empty: no debug images).
  DynamicCollector(const frontend::DynamicSceneOptions& options, const std::string& output_dir);
  // Frame `index` of the dataset: its report and result.
  void Add(std::size_t index, const frontend::DynamicFrameReport& report,
           const frontend::FrameResult& result);
  DynamicRunSummary Summary() const;

 private:
  frontend::DynamicSceneOptions options_;
  std::string debug_dir_;
  DynamicRunSummary sum_;
  double masked_sum_ = 0.0;
  double truth_fraction_sum_ = 0.0;
  int truth_frames_ = 0;
  std::vector<double> filter_ms_, mask_ms_;
};

nlohmann::ordered_json DynamicJson(const DynamicRunSummary& s);

}  // namespace cairn::system
