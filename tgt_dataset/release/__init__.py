"""Versioned, immutable dataset releases (`tgt release`, `tgt release verify`)."""
