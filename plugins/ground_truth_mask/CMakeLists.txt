# Mask provider "ground_truth_mask": the dataset's own per-frame dynamic masks (cairn sim writes
# them; io reads them with DatasetOptions::load_masks) as static-region masks (docs/dynamic.md).
find_package(OpenCV 4.6 REQUIRED COMPONENTS core)
cairn_add_plugin(ground_truth_mask SOURCES src/ground_truth_mask.cc DEPS opencv_core)
