cairn_add_test(eval alignment SOURCES alignment_test.cc DEPS cairn::eval)
cairn_add_test(eval metrics SOURCES metrics_test.cc DEPS cairn::eval cairn::io)
cairn_add_test(eval evo_reference SOURCES evo_reference_test.cc DEPS cairn::eval cairn::io)
cairn_add_test(eval plot SOURCES plot_test.cc DEPS cairn::eval cairn::io opencv_imgcodecs opencv_imgproc)
