"""Hop Designer's application layer: the Viser GUI and the command line."""

__all__: list[str] = []
