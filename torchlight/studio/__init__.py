"""The studio: paint the light you want in a browser, see where the luminaires go (backend so far:
:mod:`torchlight.studio.server`)."""
