"""Verification studies: restitution, pair-style equivalence, accuracy of the analytic theory."""
