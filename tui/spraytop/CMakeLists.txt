# spraytop, the operator dashboard (ncursesw).
