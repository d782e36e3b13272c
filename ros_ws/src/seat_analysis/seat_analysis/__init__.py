"""Streaming transmissibility (H1, coherence), resonance, ISO 2631-1 metrics, SEAT; bags too."""
