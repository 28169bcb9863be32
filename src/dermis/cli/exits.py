"""How the command line ends, beside success: the exit statuses and the one line a Ctrl-C gets."""

EXIT_USER_ERROR = 2  # a mistake in what was asked (one `error:` line said why)
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as shells report a Ctrl-C
INTERRUPTED = "interrupted: stopped by Ctrl-C; no half-written file is left (a batch run again goes on where it stopped)"
