"""Task I of the paper: the layout chain of thought over areas and views, the MST fallback."""
