"""Reduced-order valve model inside a compressor cycle simulator."""
