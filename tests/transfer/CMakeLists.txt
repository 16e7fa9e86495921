sv_add_test(sv_transfer_test SOURCES transfer_test.cc refusal_test.cc real_data_test.cc
            DEPS sv_transfer sv_transfer_eval sv_synth)
add_dependencies(sv_transfer_test sparseview)  # InfoResiduals runs the executable.
