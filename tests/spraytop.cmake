# Tests of spraytop, the operator dashboard.
