"""Tracer scene -> POV-Ray SDL, and running povray as a second engine. Knows no USD."""
