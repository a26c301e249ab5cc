"""bandsim: DEM study of axial segregation in a rotating drum (Taberlet, Losert & Richard 2004)."""

__version__ = "0.1.0"
