cairn_add_test(core check SOURCES check_test.cc DEPS cairn::core)
cairn_add_test(core enum_names SOURCES enum_names_test.cc DEPS cairn::core)
cairn_add_test(core descriptor_distance SOURCES descriptor_distance_test.cc DEPS cairn::core)
cairn_add_test(core parse_error SOURCES parse_error_test.cc DEPS cairn::core)
