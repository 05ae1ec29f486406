"""Built-in 2.5-D simulator over ProcTHOR and procedural houses."""

__all__: list[str] = []
