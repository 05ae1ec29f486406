"""Scene-graph layers: viewpoints, objects and rooms, each usable on its own."""

__all__: list[str] = []
