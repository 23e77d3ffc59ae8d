cairn_add_test(system system SOURCES system_test.cc DEPS cairn::system)
target_compile_definitions(test_system_system PRIVATE CAIRN_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cairn_add_test(system stage_worker SOURCES stage_worker_test.cc DEPS Threads::Threads)
target_include_directories(test_system_stage_worker PRIVATE ${PROJECT_SOURCE_DIR}/system/src)
