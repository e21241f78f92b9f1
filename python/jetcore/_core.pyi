# Type stubs for the compiled module jetcore._core (kept beside each binding's Rust file).
__version__: str
