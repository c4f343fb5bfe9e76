"""placeholder: filled by the theory work (issue 2)."""
