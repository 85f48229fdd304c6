//! (being built: SVG/PNG plots for fits and simulations)
