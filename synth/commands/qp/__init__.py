"""commands/qp."""
