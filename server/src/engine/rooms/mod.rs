//! Room segmentation (in progress).
