"""Writers and readers. Nothing here computes physics."""
