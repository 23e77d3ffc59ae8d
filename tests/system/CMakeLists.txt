cairn_add_test(system system SOURCES system_test.cc DEPS cairn::system)
