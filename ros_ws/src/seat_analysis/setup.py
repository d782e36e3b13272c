"""ament_python package: metadata, entry points and data files are declared in setup.cfg."""

from setuptools import setup

setup()
