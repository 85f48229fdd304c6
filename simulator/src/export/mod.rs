//! (being built: predictor coefficient-set export)
