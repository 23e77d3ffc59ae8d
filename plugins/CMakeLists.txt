# Feature plugins: one add_subdirectory line per plugin folder (each folder calls
# cairn_add_plugin, cmake/CairnPlugins.cmake). cairn::plugins, generated below, registers every
# one of them; see docs/plugins.md.
include(CairnPlugins)

# Not a plugin: the ONNX Runtime session wrapper (cairn::onnx_runtime) the ONNX plugins share.
add_subdirectory(onnx_runtime)
add_subdirectory(orb)
add_subdirectory(superpoint_lightglue)
add_subdirectory(alike)
add_subdirectory(bow)
# Mask providers (frontend/mask_provider.h).
add_subdirectory(ground_truth_mask)
add_subdirectory(onnx_segmentation)

# Keep last: the registry of every plugin added above.
cairn_add_plugin_registry(cairn_plugins BUILTIN)
add_library(cairn::plugins ALIAS cairn_plugins)
set_target_properties(cairn_plugins PROPERTIES EXPORT_NAME plugins)
install(TARGETS cairn_plugins EXPORT CairnTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
