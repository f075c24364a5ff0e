"""Support shared by the library, the command line and the derivation scripts.

Standard library only, and it imports nothing of the package above it:
``version`` (the package version), ``cache`` (the on-disk cache: atomic
writes, keys that include a digest of the code, lock-free reads) and
``arguments`` (the argument parser that reports a usage error as one line).
"""
