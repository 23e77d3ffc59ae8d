cairn_add_test(backend g2o_io SOURCES g2o_io_test.cc DEPS cairn::backend)
cairn_add_test(backend chordal_initialization SOURCES chordal_initialization_test.cc DEPS cairn::backend)
cairn_add_test(backend pose_graph_optimizer SOURCES pose_graph_optimizer_test.cc DEPS cairn::backend)
