# client: see issue 3
