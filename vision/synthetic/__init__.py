"""The synthetic camera: frames rendered from the plant's state, with exact ground truth."""
