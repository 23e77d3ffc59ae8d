cairn_add_test(io trajectory_io SOURCES trajectory_io_test.cc DEPS cairn::io)
