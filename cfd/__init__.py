"""Quasi-steady 2D flow through the port and reed gap."""
