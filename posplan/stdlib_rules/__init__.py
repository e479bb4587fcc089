"""The standard rule library: ``.rules`` files shipped with posplan (the prelude first)."""
