"""Slow, obvious implementations that the fast code is tested against."""
