"""Figures (matplotlib, imported lazily, Agg backend); no computation happens here."""
