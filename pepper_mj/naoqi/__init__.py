"""The qi transport: a Pepper over libqi (real or virtual), reaching it, and the virtual Pepper."""
