"""Stubs generated at build time from proto/mugl/v1/*.proto (protoc and
grpc_python_plugin, by client/python/CMakeLists.txt); never edited by hand.

The generated modules' imports of each other are rewritten to relative ones
(client/python/fix_stub_imports.py) so that they live inside the package; the
descriptors keep their proto names (mugl/v1/motion.proto), as the server's
reflection service reports them.
"""
