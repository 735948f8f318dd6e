"""Grasp recognition from glove + tracker streams: features, live segmentation, the classifier models by
name (models: entry points of group pbd_grasp.grasp_classifiers; classifier: logistic, knn), training.
Plain Python; may import glove/ and the layers below it."""

# The shipped model: demonstrators 0..TRAIN_DEMONSTRATORS-1, TRAIN_TRIALS demonstrations per type each;
# held-out evaluations use demonstrators from TEST_DEMONSTRATOR_START on.
TRAIN_DEMONSTRATORS = 24
TRAIN_TRIALS = 4
TRAIN_SEED = 0
TEST_DEMONSTRATOR_START = 1000
