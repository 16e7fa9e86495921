# Guided matching against ground truth: a synthetic scene with known cameras and visibility, and
# Merton College with its true cameras (evaluation only).
sv_add_test(matching_test SOURCES guided_matching_test.cc
            DEPS sv_matching sv_transfer sv_transfer_eval sv_synth sv_vgg)
