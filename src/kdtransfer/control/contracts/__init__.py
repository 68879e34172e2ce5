"""The contracts every task and limit of the controllers fulfils."""
