# tests/verification
