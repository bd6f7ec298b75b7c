# server: see issue 3
