cairn_add_test(factors lie_groups SOURCES lie_groups_test.cc DEPS cairn::factors)
cairn_add_test(factors pose_manifold SOURCES pose_manifold_test.cc DEPS cairn::factors)
