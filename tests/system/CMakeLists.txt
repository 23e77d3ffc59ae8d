cairn_add_test(system system SOURCES system_test.cc DEPS cairn::system)
target_compile_definitions(test_system_system PRIVATE CAIRN_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cairn_add_test(system plugin_config SOURCES config_test.cc DEPS cairn::system)
