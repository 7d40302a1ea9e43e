# bash completion for susp, suspd and suspsim (suspftc). Read from the programs' own --help at
# completion time, so it never falls behind them: the subcommands (the "Subcommands:" section)
# after the program, then the options of the subcommand (or the program) typed so far, and
# file names where an option takes a file. Installed as
# share/bash-completion/completions/{susp,suspd,suspsim}.

# The words of a help section: the first word of each line indented by two spaces after the
# line "NAME:", up to the next blank line.
_suspftc_section() {
  awk -v s="$1:" '$0 == s {on = 1; next} on && /^$/ {on = 0} on && /^  [^ ]/ {print $1}'
}

_suspftc() {
  local cur prog sub word i help
  cur=${COMP_WORDS[COMP_CWORD]}
  prog=${COMP_WORDS[0]}
  # The subcommand: the first word after the program that the program lists as one.
  local subs
  subs=$("$prog" --help 2>/dev/null | _suspftc_section Subcommands)
  sub=""
  for ((i = 1; i < COMP_CWORD; i++)); do
    word=${COMP_WORDS[i]}
    if [[ " $subs " == *" $word "* ]]; then
      sub=$word
      break
    fi
  done
  case ${COMP_WORDS[COMP_CWORD - 1]} in
    --scenario | --config | --record | --out | --spec | --campaign | --merge | --security)
      COMPREPLY=($(compgen -f -- "$cur"))
      compopt -o filenames 2>/dev/null
      return
      ;;
  esac
  if [[ $cur == -* ]]; then
    if [[ -n $sub ]]; then help=$("$prog" "$sub" --help 2>/dev/null); else help=$("$prog" --help 2>/dev/null); fi
    # Every long option the help names ("-h,--help", "--domain INT", ...).
    COMPREPLY=($(compgen -W "$(grep -oE -- '--[a-z][a-z0-9-]*' <<<"$help" | sort -u)" -- "$cur"))
    return
  fi
  if [[ -z $sub && -n $subs ]]; then
    COMPREPLY=($(compgen -W "$subs" -- "$cur"))
    return
  fi
  COMPREPLY=($(compgen -f -- "$cur"))
  compopt -o filenames 2>/dev/null
}

complete -F _suspftc susp suspd suspsim
