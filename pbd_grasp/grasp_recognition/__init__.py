"""Grasp recognition from glove + tracker streams: features, live segmentation, classifier, training."""
