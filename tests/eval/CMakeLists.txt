# Image-quality measures of `sparseview eval` (core/eval/image_metrics.h) on hand-made images.
sv_add_test(eval_test SOURCES image_metrics_test.cc DEPS sv_eval)
